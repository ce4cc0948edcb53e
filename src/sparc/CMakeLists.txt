# SPARC (Sect. 6): the explicit-stress, implicit-velocity time step.
mfsoil_scheme(sparc PUBLIC mfsoil_scenario mfsoil_solve PRIVATE fmt::fmt)
