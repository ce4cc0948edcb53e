# SPARC (Sect. 6): the explicit-stress, implicit-velocity time step.
mfsoil_module(sparc PUBLIC mfsoil_scenario mfsoil_solve PRIVATE fmt::fmt)
