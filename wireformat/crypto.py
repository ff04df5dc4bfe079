"""AES encryption of frame bodies, exactly as protobuf_comm does it (wire-spec section 3).

* key = SHA-256 applied 8 times to the raw key string (OpenSSL ``EVP_BytesToKey`` with SHA-256,
  no salt, count 8), truncated to the AES key size;
* CBC IV = first 16 bytes of SHA-256 of a 64-bit little-endian counter that is incremented before
  each encryption and starts from 8 random bytes (only needed to reproduce the C++ bytes);
* PKCS#7 padding, always 1..16 bytes.

No I/O here: an :class:`Encryptor` turns plaintext into a frame body, a :class:`Decryptor` turns
a body back into plaintext or raises :class:`~wireformat.errors.DecryptionError`.
"""

from __future__ import annotations

import enum
import hashlib
import os
import struct

from cryptography.hazmat.primitives.ciphers import Cipher as _AesCipher
from cryptography.hazmat.primitives.ciphers import CipherContext, algorithms, modes

from wireformat.errors import DecryptionError, UnknownCipher

BLOCK = 16
IV_LEN = 16
_COUNTER = struct.Struct("<Q")
_U64 = 1 << 64
_U64_MASK = _U64 - 1
_sha256 = hashlib.sha256


class Cipher(enum.IntEnum):
    """Cipher ids of the frame header's second byte."""

    NONE = 0
    AES_128_ECB = 1
    AES_128_CBC = 2
    AES_256_ECB = 3
    AES_256_CBC = 4

    @property
    def wire_name(self) -> str:
        """The name protobuf_comm accepts for this cipher (``aes-128-cbc``; ``none``)."""
        return _NAMES[self]

    @property
    def key_len(self) -> int:
        return 0 if self is Cipher.NONE else (16 if self in _AES128 else 32)

    @property
    def uses_iv(self) -> bool:
        return self in (Cipher.AES_128_CBC, Cipher.AES_256_CBC)

    @classmethod
    def from_name(cls, name: str) -> Cipher:
        """Look a cipher up by its protobuf_comm name (case-sensitive, as the C++ library)."""
        for cipher, cipher_name in _NAMES.items():
            if cipher_name == name:
                return cipher
        known = ", ".join(_NAMES.values())
        raise UnknownCipher(f"unknown cipher {name!r}; known: {known}")


_NAMES = {
    Cipher.NONE: "none",
    Cipher.AES_128_ECB: "aes-128-ecb",
    Cipher.AES_128_CBC: "aes-128-cbc",
    Cipher.AES_256_ECB: "aes-256-ecb",
    Cipher.AES_256_CBC: "aes-256-cbc",
}
_AES128 = (Cipher.AES_128_ECB, Cipher.AES_128_CBC)

CIPHER_BY_ID: dict[int, Cipher] = {c.value: c for c in Cipher}

#: The cipher the referee box uses on the team channels.
TEAM_CIPHER = Cipher.AES_128_CBC


def derive_key(key_string: str | bytes, cipher: Cipher) -> bytes:
    """Derive the AES key for ``cipher`` from a configured key string (EVP_BytesToKey, SHA-256)."""
    if cipher is Cipher.NONE:
        raise UnknownCipher("cipher 'none' has no key")
    raw = key_string.encode() if isinstance(key_string, str) else key_string
    digest = hashlib.sha256(raw).digest()
    for _ in range(7):
        digest = hashlib.sha256(digest).digest()
    return digest[: cipher.key_len]


def iv_from_counter(counter: int) -> bytes:
    """The CBC IV the C++ library uses for a given counter value."""
    return hashlib.sha256(_COUNTER.pack(counter % _U64)).digest()[:IV_LEN]


_PADDING = [bytes((n,)) * n for n in range(BLOCK + 1)]


# Creating an OpenSSL cipher context costs about 25 times more than encrypting a small frame, so
# both sides keep one long-lived CBC context per key and steer its chaining:
# * encryption with a fresh random IV: feed one random block R before the message. The context
#   outputs X = AES(R ^ chain) and then the message CBC-encrypted with IV = X, so its output *is*
#   the frame body IV || ciphertext. X is unpredictable because R is.
# * encryption with a given IV (the C++ counter scheme, or an explicit IV): XOR the wanted IV and
#   the context's chain into the first plaintext block.
# * decryption: feed IV || ciphertext; CBC decryption of each block only needs the block before it,
#   so every output block but the first (dropped) is the plaintext.
_IV_POOL_BLOCKS = 256


class Encryptor:
    """Encrypts frame bodies with one cipher and key.

    CBC IVs: by default fresh random ones (any unpredictable IV interoperates with the C++
    peers). With ``counter_seed`` the encryptor reproduces the C++ library's IVs exactly: the
    first 16 bytes of SHA-256 of a 64-bit little-endian counter incremented before each frame
    (the golden vectors use seed 0).
    """

    def __init__(
        self, key_string: str | bytes, cipher: Cipher = TEAM_CIPHER, counter_seed: int | None = None
    ) -> None:
        if cipher is Cipher.NONE:
            raise UnknownCipher("an Encryptor needs a real cipher; use no encryptor for plaintext")
        if not key_string:
            raise UnknownCipher("an empty key string means 'encryption off', not a key")
        self.cipher = cipher
        self.cipher_id = int(cipher)
        self._cbc = cipher.uses_iv  # plain attribute: enum properties are slow on the hot path
        algorithm = algorithms.AES(derive_key(key_string, cipher))
        self._chain = bytes(BLOCK)  # last ciphertext block the CBC context chains from
        if cipher.uses_iv:
            self._context = _AesCipher(algorithm, modes.CBC(self._chain)).encryptor()
        else:
            self._context = _AesCipher(algorithm, modes.ECB()).encryptor()
        self.counter: int | None = None if counter_seed is None else counter_seed % _U64
        self._pool = b""
        self._pool_pos = 0

    def next_iv(self) -> bytes:
        """The C++ counter IV for the next frame (advances the counter)."""
        if self.counter is None:
            raise UnknownCipher("this encryptor uses random IVs; give counter_seed for C++ IVs")
        self.counter = (self.counter + 1) & _U64_MASK
        return _sha256(_COUNTER.pack(self.counter)).digest()[:IV_LEN]

    def encrypt(self, plaintext: bytes, iv: bytes | None = None) -> bytes:
        """Return the frame body: ``IV || AES(PKCS7(plaintext))`` for CBC, the ciphertext for ECB.

        ``iv`` overrides the IV source (for deterministic output); it is ignored for ECB.
        """
        padded = plaintext + _PADDING[BLOCK - len(plaintext) % BLOCK]
        if not self._cbc:
            return self._context.update(padded)
        if iv is None:
            if self.counter is None:
                pos = self._pool_pos
                if pos >= len(self._pool):
                    self._pool, pos = os.urandom(BLOCK * _IV_POOL_BLOCKS), 0
                self._pool_pos = pos + BLOCK
                body = self._context.update(self._pool[pos : pos + BLOCK] + padded)
                self._chain = body[-BLOCK:]
                return body
            iv = self.next_iv()
        elif len(iv) != IV_LEN:
            raise UnknownCipher(f"a CBC IV has 16 bytes, got {len(iv)}")
        first = (
            int.from_bytes(padded[:BLOCK]) ^ int.from_bytes(iv) ^ int.from_bytes(self._chain)
        ).to_bytes(BLOCK)
        ciphertext = self._context.update(first + padded[BLOCK:])
        self._chain = ciphertext[-BLOCK:]
        return iv + ciphertext


class Decryptor:
    """Decrypts frame bodies with whichever of the four ciphers the frame header names.

    The key for each cipher id is derived on first use and cached, as the C++ receiver does.
    """

    def __init__(self, key_string: str | bytes) -> None:
        if not key_string:
            raise UnknownCipher("an empty key string means 'encryption off', not a key")
        self._key_string = key_string
        # cipher id -> (decryption context, uses an IV); keyed by int for the hot path
        self._contexts: dict[int, tuple[CipherContext, bool]] = {}

    def decrypt(self, cipher_id: int, body: bytes) -> bytes:
        entry = self._contexts.get(cipher_id)
        if entry is None:
            entry = self._context_for(cipher_id)
        context, uses_iv = entry
        size = len(body)
        if uses_iv:
            if size < IV_LEN + BLOCK or size % BLOCK:
                raise DecryptionError("CBC body is not an IV plus a whole number of blocks")
            plain = context.update(body)[BLOCK:]
        else:
            if not size or size % BLOCK:
                raise DecryptionError("ciphertext is not a whole number of blocks")
            plain = context.update(body)
        n = plain[-1]
        if not 1 <= n <= BLOCK or plain[-n:] != _PADDING[n]:
            raise DecryptionError("bad PKCS#7 padding (wrong key?)")
        return plain[:-n]

    def _context_for(self, cipher_id: int) -> tuple[CipherContext, bool]:
        cipher = CIPHER_BY_ID.get(cipher_id)
        if cipher is None:
            raise DecryptionError(f"unknown cipher id {cipher_id}")
        if cipher is Cipher.NONE:
            raise DecryptionError("cipher id 0 is not encrypted")
        algorithm = algorithms.AES(derive_key(self._key_string, cipher))
        mode: modes.CBC | modes.ECB = modes.CBC(bytes(BLOCK)) if cipher.uses_iv else modes.ECB()
        entry = (_AesCipher(algorithm, mode).decryptor(), cipher.uses_iv)
        self._contexts[cipher_id] = entry
        return entry
