#pragma once
/// \file token_hash.h
/// \brief Secrets for the library store: random tokens and ids, SHA-256 digests and constant-time
///        comparison, all through OpenSSL so that the randomness is the system CSPRNG.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace stsculpt::server::storage {

/// `bytes` bytes from OpenSSL's CSPRNG (`RAND_bytes`) as lowercase hex (2 * bytes characters).
/// \throw stsculpt::Error when the generator fails (it is never silently weakened).
std::string random_hex(std::size_t bytes);

/// A new bearer token: 32 random bytes, 64 hex characters.
std::string new_token();

/// A new library item id: 16 random bytes as 32 hex characters (URL-safe, unguessable).
std::string new_item_id();

/// SHA-256 (OpenSSL EVP) of `data` as 64 lowercase hex characters. \throw stsculpt::Error.
std::string sha256_hex(std::span<const std::byte> data);
/// SHA-256 of the bytes of a string (used for tokens). \throw stsculpt::Error.
std::string sha256_hex(std::string_view text);

/// The stored form of a token: its SHA-256 in hex. Tokens carry 256 random bits, so a plain hash
/// (no salt, no slow KDF) already makes the stored value useless to someone who reads the database.
std::string token_hash(std::string_view token);

/// True when `a` and `b` are equal. The time taken depends only on the lengths, not on where the
/// strings differ (`CRYPTO_memcmp`), so a timing observer learns nothing about a stored hash.
bool constant_time_equal(std::string_view a, std::string_view b);

} // namespace stsculpt::server::storage
