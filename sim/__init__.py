"""Closed-loop simulation: the sim tasks (C++, MuJoCo) and the HYDRA vs BC-RNN pipeline."""
