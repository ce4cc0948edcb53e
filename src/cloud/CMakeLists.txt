# Point clouds: storage, generators, boundary tags and normals, neighbour search, Lagrangian update.
# mfsoil_wmls only once that module has sources (it is being written alongside).
if(TARGET mfsoil_wmls)
  set(cloud_wmls mfsoil_wmls)
endif()
# Qhull: the Delaunay triangulations of the boundary surface (surface_mesh.cpp).
mfsoil_module(cloud PUBLIC mfsoil_tensor ${cloud_wmls} nanoflann::nanoflann PRIVATE fmt::fmt Qhull::qhull_r)
