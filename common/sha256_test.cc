#include "common/sha256.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/input_error.h"

namespace ejectid {
namespace {

namespace fs = std::filesystem;

// FIPS 180-2's examples.
TEST(Sha256Test, MatchesTheStandardsVectors) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256Test, AFileLongerThanABlockHashesAsItsBytes) {
  const fs::path d = fs::temp_directory_path() / ("ejectid_sha_" + std::to_string(getpid()));
  fs::create_directories(d);
  const std::string big(200000, 'a');
  std::ofstream(d / "big.bin", std::ios::binary) << big;
  EXPECT_EQ(Sha256OfPath(d / "big.bin"), Sha256Hex(big));
  // A folder: its files' names and hashes in name order.
  EXPECT_EQ(Sha256OfPath(d), Sha256Hex("big.bin " + Sha256Hex(big) + "\n"));
  EXPECT_THROW(Sha256OfPath(d / "missing.bin"), InputError);
  fs::remove_all(d);
}

}  // namespace
}  // namespace ejectid
