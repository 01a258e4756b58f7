format: ejectid-case/1
id: [unclosed
