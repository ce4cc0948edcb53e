# The homogeneous scheme: every point follows the affine motion of a homogeneous sample (the framework's
# check case).
mfsoil_scheme(homogeneous PUBLIC mfsoil_scenario PRIVATE fmt::fmt)
