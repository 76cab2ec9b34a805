# Arduino framework from Debian's arduino-core-avr (1.8.x), instead of the registry's
# framework-arduino-avr package. Flags follow the core's platform.txt.
import os

Import("env")  # noqa: F821 (SCons injects Import)

CORE_ROOT = os.environ.get("FLOORBOT_ARDUINO_AVR_CORE", "/usr/share/arduino/hardware/arduino/avr")

board = env.BoardConfig()  # noqa: F821
core = board.get("build.core")
variant = board.get("build.variant")

env.Append(  # noqa: F821
    CPPDEFINES=[
        ("ARDUINO", 10807),
        "ARDUINO_ARCH_AVR",
        "ARDUINO_" + board.get("build.board"),
        # avr-gcc 5.4's <float.h> defines DECIMAL_DIG only for C99 and later C, not for
        # C++11; the core's WString.cpp needs it.
        ("DECIMAL_DIG", "__DECIMAL_DIG__"),
    ],
    CPPPATH=[
        os.path.join(CORE_ROOT, "cores", core),
        os.path.join(CORE_ROOT, "variants", variant),
    ],
    # EEPROM, SPI, Wire, SoftwareSerial, HID: found by the LDF like any library.
    LIBSOURCE_DIRS=[os.path.join(CORE_ROOT, "libraries")],
)

env.Prepend(  # noqa: F821
    LIBS=[
        env.BuildLibrary(  # noqa: F821
            os.path.join("$BUILD_DIR", "FrameworkArduino"),
            os.path.join(CORE_ROOT, "cores", core),
        )
    ]
)
