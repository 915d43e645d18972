"""Stages gradcam and trust: Grad-CAM maps and the analyses of how far to trust them."""
