# digitised: targets added as the stage is built
