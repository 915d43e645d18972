# Any matplotlib colormap name; block_size is M, the number of timesteps per image.
colormap: seismic
block_size: 10
