# zlib: the point-file test writes compressed appended VTU arrays as ParaView does.
mfsoil_module_tests(io LIBS ZLIB::ZLIB)
