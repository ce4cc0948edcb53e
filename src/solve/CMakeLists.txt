# Every linear solve, through PETSc (KSP, PC, MATSHELL), behind a small interface without PETSc's types.
mfsoil_module(solve PUBLIC Eigen3::Eigen PRIVATE fmt::fmt MFSOIL::petsc)
