classes:
  box: {dimensions: [0.5, 0.4, 0.3]}
