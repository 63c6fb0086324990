"""Results store: the HDF5 files of comparisons and studies (layout, checksums, atomic writes)."""
