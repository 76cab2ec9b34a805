# AVR builder for the offline "atmelavr" platform, over Debian's gcc-avr / binutils-avr.
#
# Flags follow arduino-core-avr's platform.txt (-Os, LTO, section GC), as platformio/atmelavr
# does, so the sizes are comparable with an online build.
from SCons.Script import AlwaysBuild, Builder, Default, DefaultEnvironment

env = DefaultEnvironment()
board = env.BoardConfig()
mcu = board.get("build.mcu")

env.Replace(
    AR="avr-gcc-ar",
    AS="avr-gcc",
    CC="avr-gcc",
    CXX="avr-g++",
    GDB="avr-gdb",
    OBJCOPY="avr-objcopy",
    RANLIB="avr-gcc-ranlib",
    SIZETOOL="avr-size",
    ARFLAGS=["rc"],
    # Read by PlatformIO's "checkprogsize" (the RAM/Flash lines of `pio run`).
    SIZEPROGREGEXP=r"^(?:\.text|\.data|\.bootloader)\s+(\d+).*",
    SIZEDATAREGEXP=r"^(?:\.data|\.bss|\.noinit)\s+(\d+).*",
    SIZECHECKCMD="$SIZETOOL -A -d $SOURCES",
    SIZEPRINTCMD=f"$SIZETOOL --mcu={mcu} -C -d $SOURCES",
    # <build_dir>/<env>/firmware.elf, as with platformio/atmelavr
    PROGNAME="firmware",
    PROGSUFFIX=".elf",
)

env.Append(
    ASFLAGS=["-x", "assembler-with-cpp", "-mmcu=" + mcu],
    CCFLAGS=[
        "-Os",
        "-Wall",
        "-ffunction-sections",
        "-fdata-sections",
        "-flto",
        "-mmcu=" + mcu,
    ],
    CFLAGS=["-std=gnu11", "-fno-fat-lto-objects"],
    CXXFLAGS=[
        "-std=gnu++11",
        "-fno-exceptions",
        "-fno-threadsafe-statics",
        "-fpermissive",
    ],
    CPPDEFINES=[("F_CPU", "$BOARD_F_CPU")],
    LINKFLAGS=[
        "-Os",
        "-mmcu=" + mcu,
        "-Wl,--gc-sections",
        "-flto",
        "-fuse-linker-plugin",
    ],
    LIBS=["m"],
    BUILDERS=dict(
        ElfToHex=Builder(
            action=env.VerboseAction(
                "$OBJCOPY -O ihex -R .eeprom $SOURCES $TARGET", "Building $TARGET"
            ),
            suffix=".hex",
        )
    ),
)

if not env.get("PIOFRAMEWORK"):
    env.SConscript("frameworks/_bare.py", exports="env")

target_elf = env.BuildProgram()
target_hex = env.ElfToHex("$BUILD_DIR/${PROGNAME}", target_elf)
env.Depends(target_hex, "checkprogsize")

AlwaysBuild(
    env.Alias("size", target_elf, env.VerboseAction("$SIZEPRINTCMD", "Calculating size $SOURCE"))
)

# No "upload" target: flashing a board needs the online platform (avrdude via the registry)
# or avrdude by hand on the .hex.
Default([target_hex])
