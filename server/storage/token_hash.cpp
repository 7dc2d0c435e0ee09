#include "storage/token_hash.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <limits>
#include <memory>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt::server::storage {
namespace {

std::string to_hex(const unsigned char* data, std::size_t size) {
    static constexpr char digits[] = "0123456789abcdef";
    std::string out(size * 2, '0');
    for (std::size_t i = 0; i < size; ++i) {
        out[2 * i] = digits[data[i] >> 4];
        out[2 * i + 1] = digits[data[i] & 0x0f];
    }
    return out;
}

std::string sha256_raw_hex(const void* data, std::size_t size) {
    std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int digest_size = 0;
    if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
        EVP_DigestUpdate(ctx.get(), data, size) != 1 || EVP_DigestFinal_ex(ctx.get(), digest, &digest_size) != 1) {
        throw Error("SHA-256 failed in OpenSSL");
    }
    return to_hex(digest, digest_size);
}

} // namespace

std::string random_hex(std::size_t bytes) {
    std::vector<unsigned char> buffer(bytes);
    if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
        RAND_bytes(buffer.data(), static_cast<int>(bytes)) != 1) {
        throw Error("the random generator (OpenSSL RAND_bytes) failed");
    }
    return to_hex(buffer.data(), buffer.size());
}

std::string new_token() { return random_hex(32); }

std::string new_item_id() { return random_hex(16); }

std::string sha256_hex(std::span<const std::byte> data) { return sha256_raw_hex(data.data(), data.size()); }

std::string sha256_hex(std::string_view text) { return sha256_raw_hex(text.data(), text.size()); }

std::string token_hash(std::string_view token) { return sha256_hex(token); }

bool constant_time_equal(std::string_view a, std::string_view b) {
    // Lengths are public (every stored hash is 64 characters); only the contents must not leak.
    if (a.size() != b.size()) return false;
    return CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

} // namespace stsculpt::server::storage
