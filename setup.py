"""Build hook: compiles the firmware's portable core for the host (cffi), so the
simulator drives its motors with the same C++ that runs on the Uno. Metadata is in
pyproject.toml."""

from setuptools import setup

setup(cffi_modules=["companion/floorbot/sim/board/_firmware_build.py:ffibuilder"])
