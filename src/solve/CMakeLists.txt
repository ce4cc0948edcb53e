# Linear solvers behind one small interface: Eigen's factorisations, and GMRES with hypre's BoomerAMG.
mfsoil_module(solve PUBLIC Eigen3::Eigen PRIVATE fmt::fmt MFSOIL::hypre)
