mfsoil_module(io PUBLIC mfsoil_tensor tomlplusplus::tomlplusplus fmt::fmt)
