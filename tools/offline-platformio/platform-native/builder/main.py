# Host builder for the offline "native" platform.
#
# SCons' default tools on Linux (ar, gcc, g++, link) are Debian's gcc/g++; PlatformIO core
# adds the project's sources, libraries and build_flags.
from SCons.Script import AlwaysBuild, Default, DefaultEnvironment

env = DefaultEnvironment()

program = env.BuildProgram()

# `pio run -t exec` runs the host program, as with platformio/native.
exec_action = env.VerboseAction("$SOURCE $PROGRAM_ARGS", "Executing $SOURCE")
AlwaysBuild(env.Alias("exec", program, exec_action))
AlwaysBuild(env.Alias("upload", program, exec_action))

Default([program])
