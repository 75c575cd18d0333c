"""Robot model files, their parameter tables and loaders. No other package
knows a model file's path: use the loaders here."""
