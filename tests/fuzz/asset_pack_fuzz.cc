// libFuzzer target: the original asset-pack loader (tasks::LoadAssetPack): a
// pack with one category folder of pictures, whose configs/config_3.yaml is
// the input; after a line "#---ref_exp.json---", the rest of the input is that
// category's ref_exp.json. Every input either loads or throws
// std::runtime_error with a message. The pack lives in a temporary folder
// (on /dev/shm when there is one) made once per process.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "tasks/asset_pack.h"

namespace {

namespace fs = std::filesystem;

void Write(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

const fs::path& Pack() {
  static const fs::path pack = [] {
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    const fs::path dir = base / ("wiser-asset-pack-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(dir / "configs");
    const fs::path images = dir / "images" / "3_animal";
    fs::create_directories(images);
    for (const char* name : {"train_cat.png", "train_dog.png", "train_fox.png", "test_owl.png",
                             "test_bee.png", "test_elk.jpg"}) {
      Write(images / name, "");  // the loader checks that pictures exist, no more
    }
    std::atexit([] {
      std::error_code ignored;
      fs::remove_all(Pack(), ignored);
    });
    return dir;
  }();
  return pack;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path& pack = Pack();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSeparator = "#---ref_exp.json---\n";
  const std::size_t split = input.find(kSeparator);
  Write(pack / "configs" / "config_3.yaml", input.substr(0, split));
  const fs::path ref_exp = pack / "images" / "3_animal" / "ref_exp.json";
  if (split == std::string_view::npos) {
    std::error_code ignored;
    fs::remove(ref_exp, ignored);
  } else {
    Write(ref_exp, input.substr(split + kSeparator.size()));
  }
  try {
    (void)wiser::tasks::LoadAssetPack(pack.string());
  } catch (const std::runtime_error&) {
  }
  return 0;
}
