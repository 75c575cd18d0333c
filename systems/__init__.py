"""Drake LeafSystems of the project and the numerics they use (DRM library,
support-rooted dynamics)."""
