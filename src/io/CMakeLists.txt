# mfsoil_cloud: the VTU writer also takes a PointCloud (checkpoints will too). zlib: the point-file reader
# inflates compressed VTU arrays (vtkZLibDataCompressor, ParaView's and meshio's compressed output).
mfsoil_module(io PUBLIC mfsoil_tensor mfsoil_cloud tomlplusplus::tomlplusplus fmt::fmt PRIVATE ZLIB::ZLIB)
