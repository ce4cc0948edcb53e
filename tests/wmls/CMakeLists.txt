# The convergence study uses the cloud module's neighbour search.
mfsoil_module_tests(wmls LIBS mfsoil_cloud)
