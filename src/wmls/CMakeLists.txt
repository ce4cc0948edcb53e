# Weighted moving least squares (Sect. 4): bases, weights, stencils, sparse operators. Knows nothing of soil.
mfsoil_module(wmls PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
