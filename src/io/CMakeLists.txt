# mfsoil_cloud: the VTU writer also takes a PointCloud (checkpoints will too).
mfsoil_module(io PUBLIC mfsoil_tensor mfsoil_cloud tomlplusplus::tomlplusplus fmt::fmt)
