designer_module(params
  SOURCES FeedZoneSpec.cpp Parameters.cpp Validate.cpp StudyFile.cpp Range.cpp Fidelity.cpp
  PUBLIC_DEPS designer::core
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
