# FPM (Sect. 5): the linearised, fully implicit velocity-pressure time step.
mfsoil_scheme(fpm PUBLIC mfsoil_scenario mfsoil_solve PRIVATE fmt::fmt)
