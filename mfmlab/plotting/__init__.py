"""Plot and animation helpers: the package draws, the notebooks call one function per figure."""
