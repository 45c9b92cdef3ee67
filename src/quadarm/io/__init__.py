"""Run outputs: HDF5 logs written in chunks, run folders, config and metrics files."""
