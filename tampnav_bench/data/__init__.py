"""Training data of the TAMP-Nav agent: key-node mining (paper Alg. 1) and the CoT SFT export."""
