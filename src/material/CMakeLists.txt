mfsoil_module(material PUBLIC mfsoil_tensor PRIVATE fmt::fmt)
