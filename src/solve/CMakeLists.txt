# Linear (and later nonlinear) solvers behind small interfaces; Eigen's implementations first.
mfsoil_module(solve PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
