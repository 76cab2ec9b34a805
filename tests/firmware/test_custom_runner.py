"""PlatformIO test runner for `test_framework = custom` (the offline envs).

PlatformIO's own doctest runner, which parses the doctest output into test cases, minus its
library dependency on the registry's doctest/doctest: offline, doctest.h comes from Debian's
doctest-dev (platformio-offline.ini adds -I/usr/include/doctest).
"""

import click
from platformio import app
from platformio.test.runners.doctest import DoctestTestRunner

# First line of an AddressSanitizer/LeakSanitizer report, and of an UndefinedBehaviorSanitizer one.
SANITIZER_REPORT_STARTS = ("==ERROR: ", ": runtime error: ")


class CustomTestRunner(DoctestTestRunner):
    EXTRA_LIB_DEPS = None

    def __init__(self, test_suite, project_config, options=None):
        # PlatformIO 6.2 bug: the build of one suite (a nested `pio run`) resets the
        # session's custom config, so the next suite's runner would look up its env in
        # platformio.ini instead of the -c config (platformio-offline.ini) and fail with
        # "Please specify platform for 'native_offline' environment". Restore it.
        app.set_session_var("custom_project_conf", project_config.path)
        super().__init__(test_suite, project_config, options)
        self._in_sanitizer_report = False

    def on_testing_line_output(self, line):
        # A sanitizer stops the program with exit status 1, which PlatformIO reports only as
        # "Program received signal SIGHUP"; without -v the report itself would not be shown.
        if not self.options.verbose:
            if any(start in line for start in SANITIZER_REPORT_STARTS):
                self._in_sanitizer_report = True
            if self._in_sanitizer_report:
                click.echo(line, nl=False)
        super().on_testing_line_output(line)
