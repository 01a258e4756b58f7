# identify: targets added as the stage is built
