// Names read from files are checked before they become file names or paths.
#include "pebbledem/core/names.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_support.h"

namespace pebbledem {
namespace {

using testing::ErrorOf;

TEST(Names, ASafeIdIsAFileNameAndNothingElse) {
  for (const char* ok : {"pebble-01", "lamp_03.b", "A9"}) {
    EXPECT_EQ(ErrorOf([&] { CheckSafeId("p.toml", "id", ok); }), "") << ok;
  }
  for (const std::string& bad : {std::string("../evil"),
                                 std::string(".hidden"),
                                 std::string("a/b"),
                                 std::string("a\\b"),
                                 std::string(""),
                                 std::string("tab\there"),
                                 std::string(101, 'x'),
                                 std::string("<script>")}) {
    const std::string message = ErrorOf([&] { CheckSafeId("p.toml", "id", bad); });
    EXPECT_EQ(message.rfind("p.toml: id = \"", 0), 0u) << message;
    EXPECT_NE(message.find("it becomes a file name"), std::string::npos) << message;
  }
  // A control character is shown escaped, never written into the message as it is.
  EXPECT_NE(ErrorOf([] { CheckSafeId("p.toml", "id", "a\nb"); }).find("a\\x0ab"),
            std::string::npos);
}

TEST(Names, AReservedIdIsRefusedNamingTheFileFieldAndTheReservedNames) {
  const std::vector<std::string> reserved = {"summary.csv", "library", "failed"};
  EXPECT_EQ(ErrorOf([&] { CheckIdNotReserved("p.toml", "id", "pebble-01", reserved); }), "");
  EXPECT_EQ(ErrorOf([&] { CheckIdNotReserved("p.toml", "id", "summary.csv", reserved); }),
            "p.toml: id = \"summary.csv\": expected a name other than failed, library, "
            "summary.csv (the output folder's own files)");
}

TEST(Names, APathInAnIndexStaysInsideItsFolder) {
  for (const char* ok : {"a.json", "clumps/a.json", "./a.json"}) {
    EXPECT_EQ(ErrorOf([&] { CheckInsidePath("library.json", "clumps[0]", ok); }), "") << ok;
  }
  for (const char* bad : {"/etc/passwd", "../a.json", "clumps/../../a.json", ""}) {
    const std::string message = ErrorOf([&] { CheckInsidePath("library.json", "clumps[0]", bad); });
    EXPECT_NE(message.find("library.json: clumps[0] = \""), std::string::npos) << message;
    EXPECT_NE(message.find("a relative path inside its folder"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace pebbledem
