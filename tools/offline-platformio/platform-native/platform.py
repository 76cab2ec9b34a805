# Dev-platform class for the offline "native" platform: nothing beyond PlatformBase is needed,
# the system compiler is on PATH and there are no packages to resolve.
from platformio.public import PlatformBase


class NativePlatform(PlatformBase):
    pass
