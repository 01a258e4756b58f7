format: ejectid-seat/1
name: x
parameters: {}
