format: ejectid-case/1
id: &a x
seat: *a
film: {file: "f\x01", fps: 1e999}
