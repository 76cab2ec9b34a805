#include "messages.h"

namespace protocol {

uint8_t command_body_length(uint8_t type) {
  switch (type) {
    case kCmdHello: return 1;
    case kCmdPing: return 0;
    case kCmdDrive: return 4;
    case kCmdStop: return 0;
    case kCmdEstop: return 0;
    case kCmdEstopClear: return 0;
    case kCmdPan: return 1;
    case kCmdLook: return 1;
    case kCmdConfigSet: return 3;
    case kCmdConfigGet: return 1;
    case kCmdStatus: return 0;
    case kCmdTelemetry: return 2;
    case kCmdMotorTest: return 3;
    case kCmdConfigReset: return 0;
    case kCmdBye: return 0;
    default: return kVariableLength;
  }
}

}  // namespace protocol
