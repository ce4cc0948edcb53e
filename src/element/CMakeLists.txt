mfsoil_module(element PUBLIC mfsoil_material PRIVATE fmt::fmt)
