# Dev-platform class for the offline "atmelavr" platform: the toolchain and the Arduino core
# come from Debian packages, so there are no PlatformIO packages to resolve.
from platformio.public import PlatformBase


class AtmelavrPlatform(PlatformBase):
    pass
