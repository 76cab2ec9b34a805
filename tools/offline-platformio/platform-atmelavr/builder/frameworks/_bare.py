# No framework: the builder's flags alone (as platformio/atmelavr's _bare.py).
Import("env")  # noqa: F821 (SCons injects Import)
