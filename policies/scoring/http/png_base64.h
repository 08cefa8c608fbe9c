// PNG encoding and base64 for images sent to HTTP scoring servers (data URLs
// for OpenAI-compatible multimodal requests, `rgb_png_b64` for the GWM server).
//
// Free functions without state: safe to call from any thread.
//
// Base64 is Boost.Beast's (boost/beast/core/detail/base64.hpp), wrapped here so
// that nothing else depends on it. Why that one: Beast is already our HTTP
// library and header-only, and its encoder writes padded RFC 4648 base64 of a
// whole buffer in one pass. The public alternative, Boost.Serialization's
// dataflow iterators (base64_from_binary + transform_width), neither pads nor
// decodes padding, so both would have to be patched by hand, and it runs
// through per-character iterator adaptors. Beast's functions live in a detail
// namespace (no stability promise): png_base64_test pins them with the RFC 4648
// test vectors, and this file is the only place to change if they move.
#pragma once

#include <string>
#include <string_view>

#include "scenes/image.h"

namespace wiser::policies {

// Lossless PNG (8-bit RGB, OpenCV imencode) of `image`; identical images give
// identical bytes. Throws std::invalid_argument if the image is empty or its
// data size is not width * height * 3, std::runtime_error if encoding fails.
std::string EncodePng(const scenes::ImageRgb8& image);

// Standard base64 (RFC 4648 alphabet, '=' padding, no line breaks).
std::string Base64Encode(std::string_view bytes);

// Strict inverse of Base64Encode: the length must be a multiple of 4, only
// alphabet characters, at most two '=' and only at the end. Throws
// std::invalid_argument naming the first bad position otherwise.
std::string Base64Decode(std::string_view text);

// "data:image/png;base64," + Base64Encode(EncodePng(image)). Throws as EncodePng.
std::string PngDataUrl(const scenes::ImageRgb8& image);

}  // namespace wiser::policies
