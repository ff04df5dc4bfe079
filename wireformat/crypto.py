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
from cryptography.hazmat.primitives.ciphers import algorithms, modes

from wireformat.errors import DecryptionError, UnknownCipher

BLOCK = 16
IV_LEN = 16
_COUNTER = struct.Struct("<Q")
_U64 = 1 << 64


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


def pkcs7_pad(data: bytes) -> bytes:
    n = BLOCK - len(data) % BLOCK
    return data + bytes((n,)) * n


def pkcs7_unpad(data: bytes) -> bytes:
    if not data or len(data) % BLOCK:
        raise DecryptionError("ciphertext is not a whole number of blocks")
    n = data[-1]
    if not 1 <= n <= BLOCK or data[-n:] != bytes((n,)) * n:
        raise DecryptionError("bad PKCS#7 padding (wrong key?)")
    return data[:-n]


class Encryptor:
    """Encrypts frame bodies with one cipher and key; holds the CBC IV counter.

    ``counter_seed`` fixes the counter's start (the golden vectors use 0); by default it is drawn
    from 8 random bytes, as the C++ library does for every new encryptor.
    """

    def __init__(
        self, key_string: str | bytes, cipher: Cipher = TEAM_CIPHER, counter_seed: int | None = None
    ) -> None:
        if cipher is Cipher.NONE:
            raise UnknownCipher("an Encryptor needs a real cipher; use no encryptor for plaintext")
        if not key_string:
            raise UnknownCipher("an empty key string means 'encryption off', not a key")
        self.cipher = cipher
        self._key = derive_key(key_string, cipher)
        self._algorithm = algorithms.AES(self._key)
        if counter_seed is None:
            counter_seed = _COUNTER.unpack(os.urandom(8))[0]
        self.counter = counter_seed % _U64

    def next_iv(self) -> bytes:
        self.counter = (self.counter + 1) % _U64
        return iv_from_counter(self.counter)

    def encrypt(self, plaintext: bytes, iv: bytes | None = None) -> bytes:
        """Return the frame body: ``IV || AES(PKCS7(plaintext))`` for CBC, the ciphertext for ECB.

        ``iv`` overrides the counter (for deterministic output); it is ignored for ECB.
        """
        padded = pkcs7_pad(plaintext)
        if self.cipher.uses_iv:
            if iv is None:
                iv = self.next_iv()
            elif len(iv) != IV_LEN:
                raise UnknownCipher(f"a CBC IV has 16 bytes, got {len(iv)}")
            enc = _AesCipher(self._algorithm, modes.CBC(iv)).encryptor()
            return iv + enc.update(padded) + enc.finalize()
        enc = _AesCipher(self._algorithm, modes.ECB()).encryptor()
        return enc.update(padded) + enc.finalize()


class Decryptor:
    """Decrypts frame bodies with whichever of the four ciphers the frame header names.

    The key for each cipher id is derived on first use and cached, as the C++ receiver does.
    """

    def __init__(self, key_string: str | bytes) -> None:
        if not key_string:
            raise UnknownCipher("an empty key string means 'encryption off', not a key")
        self._key_string = key_string
        self._algorithms: dict[Cipher, algorithms.AES] = {}

    def decrypt(self, cipher_id: int, body: bytes) -> bytes:
        try:
            cipher = Cipher(cipher_id)
        except ValueError:
            raise DecryptionError(f"unknown cipher id {cipher_id}") from None
        if cipher is Cipher.NONE:
            raise DecryptionError("cipher id 0 is not encrypted")
        algorithm = self._algorithms.get(cipher)
        if algorithm is None:
            algorithm = algorithms.AES(derive_key(self._key_string, cipher))
            self._algorithms[cipher] = algorithm
        if cipher.uses_iv:
            if len(body) < IV_LEN + BLOCK:
                raise DecryptionError("encrypted body shorter than IV plus one block")
            mode: modes.Mode = modes.CBC(body[:IV_LEN])
            data = body[IV_LEN:]
        else:
            mode = modes.ECB()
            data = body
        if not data or len(data) % BLOCK:
            raise DecryptionError("ciphertext is not a whole number of blocks")
        dec = _AesCipher(algorithm, mode).decryptor()
        return pkcs7_unpad(dec.update(data) + dec.finalize())
