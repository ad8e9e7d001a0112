# End-to-end and cross-library tests live here; unit tests live beside each library.
