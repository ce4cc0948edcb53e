# mfsoil_io: the curve table (io::Table) of an element test.
mfsoil_module(element PUBLIC mfsoil_material mfsoil_io PRIVATE fmt::fmt)
