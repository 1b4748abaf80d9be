"""What armopt draws and writes for people: units and number formatting, the figure
writer, the plots of one evaluation and its `armopt evaluate` output, and a study's
plots and one-file HTML report."""
