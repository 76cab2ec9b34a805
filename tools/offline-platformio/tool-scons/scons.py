#!/usr/bin/env python3
# Launcher for the tool-scons package: PlatformIO core runs this file with its own Python.
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))

from SCons.Script.Main import main

if __name__ == "__main__":
    sys.exit(main())
