# rigmap: the host mapper (Ceres, PCL, Eigen, LCM).
