"""Stages simulate, ingest, scale, encode, label: the raw file format, features, blocks,
scalers, images and labels."""
