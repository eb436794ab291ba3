"""Neural building blocks in torch (the ``[align]`` extra); nothing here is imported by the core."""
