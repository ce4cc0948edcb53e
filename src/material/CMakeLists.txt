# dl: a UMAT's shared library is loaded with dlopen (umat_runner.cpp).
mfsoil_module(material PUBLIC mfsoil_tensor PRIVATE fmt::fmt ${CMAKE_DL_LIBS})
