"""Fast paths behind public fallbacks: private PyTorch kernels, and the first layers' weight gradient."""
