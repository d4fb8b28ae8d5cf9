"""What a run leaves behind: run folders, plots, the SSP export and the SSP hosts."""
