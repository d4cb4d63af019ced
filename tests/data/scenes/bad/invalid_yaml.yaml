objects: [
  {model: a
