// Owns the test code's -O0 <torch/torch.h> PCH (cmake/motif.cmake: motif_test_code). Empty on
// purpose: as its own target the PCH builds beside the libraries instead of after the motif
// binary, which motif_test_support waits for.
