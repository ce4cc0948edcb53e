mfsoil_module(tensor PUBLIC Eigen3::Eigen)
