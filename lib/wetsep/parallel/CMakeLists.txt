# The only layer that includes mpi.h: the ranks of a run and what they say to one another.
wetsep_layer(wetsep_parallel PUBLIC wetsep_core wetsep_decomposition PRIVATE MPI::MPI_CXX)
