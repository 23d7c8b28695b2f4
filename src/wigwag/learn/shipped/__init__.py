"""The models wigwag ships, and how each is rebuilt from ``../shared/data`` (``make models``)."""
