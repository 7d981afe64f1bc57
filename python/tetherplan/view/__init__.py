"""The 3-D viewer of result files (`tetherplan view`, extra `[view]`)."""
