# Point clouds: storage, generators, boundary tags and normals, neighbour search, Lagrangian update.
mfsoil_module(cloud PUBLIC mfsoil_tensor mfsoil_wmls nanoflann::nanoflann PRIVATE fmt::fmt)
