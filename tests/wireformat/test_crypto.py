"""The long-lived-context CBC tricks produce standard AES-CBC, checked against a fresh context."""

from __future__ import annotations

import pytest
from cryptography.hazmat.primitives.ciphers import Cipher as AesCipher
from cryptography.hazmat.primitives.ciphers import algorithms, modes
from hypothesis import given
from hypothesis import strategies as st

from wireformat.crypto import (
    Cipher,
    Decryptor,
    Encryptor,
    derive_key,
    iv_from_counter,
    pkcs7_pad,
    pkcs7_unpad,
)
from wireformat.errors import DecryptionError, UnknownCipher

CBC = [Cipher.AES_128_CBC, Cipher.AES_256_CBC]
ECB = [Cipher.AES_128_ECB, Cipher.AES_256_ECB]


def reference_decrypt(cipher: Cipher, key: str, body: bytes) -> bytes:
    """Textbook decryption with a new context per frame."""
    algorithm = algorithms.AES(derive_key(key, cipher))
    if cipher.uses_iv:
        ctx = AesCipher(algorithm, modes.CBC(body[:16])).decryptor()
        data = body[16:]
    else:
        ctx = AesCipher(algorithm, modes.ECB()).decryptor()
        data = body
    return pkcs7_unpad(ctx.update(data) + ctx.finalize())


def reference_encrypt(cipher: Cipher, key: str, iv: bytes, plaintext: bytes) -> bytes:
    algorithm = algorithms.AES(derive_key(key, cipher))
    ctx = AesCipher(algorithm, modes.CBC(iv)).encryptor()
    return iv + ctx.update(pkcs7_pad(plaintext)) + ctx.finalize()


@given(
    cipher=st.sampled_from(CBC + ECB),
    key=st.text(min_size=1, max_size=12),
    plaintexts=st.lists(st.binary(max_size=80), min_size=1, max_size=8),
    modes_=st.lists(st.sampled_from(["random", "explicit"]), min_size=8, max_size=8),
)
def test_every_frame_is_standard_aes(
    cipher: Cipher, key: str, plaintexts: list[bytes], modes_: list[str]
) -> None:
    encryptor = Encryptor(key, cipher)
    decryptor = Decryptor(key)
    for plaintext, mode in zip(plaintexts, modes_, strict=False):
        iv = bytes(range(16)) if mode == "explicit" else None
        body = encryptor.encrypt(plaintext, iv)
        assert reference_decrypt(cipher, key, body) == plaintext
        assert decryptor.decrypt(cipher, body) == plaintext
        if cipher.uses_iv and iv is not None:
            assert body == reference_encrypt(cipher, key, iv, plaintext)


def test_random_ivs_differ_and_counter_ivs_follow_the_cpp_scheme() -> None:
    encryptor = Encryptor("randomkey", Cipher.AES_128_CBC)
    ivs = {encryptor.encrypt(b"same plaintext")[:16] for _ in range(300)}
    assert len(ivs) == 300  # crosses the IV pool refill too
    counted = Encryptor("randomkey", Cipher.AES_128_CBC, counter_seed=41)
    assert counted.encrypt(b"x")[:16] == iv_from_counter(42)
    assert counted.encrypt(b"x")[:16] == iv_from_counter(43)
    wrapped = Encryptor("randomkey", Cipher.AES_128_CBC, counter_seed=2**64 - 1)
    assert wrapped.encrypt(b"x")[:16] == iv_from_counter(0)


def test_decryptor_rejects_bad_bodies() -> None:
    decryptor = Decryptor("randomkey")
    body = Encryptor("randomkey").encrypt(b"hello")
    with pytest.raises(DecryptionError):
        decryptor.decrypt(9, body)
    with pytest.raises(DecryptionError):
        decryptor.decrypt(0, body)
    with pytest.raises(DecryptionError):
        decryptor.decrypt(2, body[:-1])
    with pytest.raises(DecryptionError):
        decryptor.decrypt(2, body[:16])
    with pytest.raises(DecryptionError):
        Decryptor("wrong").decrypt(2, body + bytes(16))  # padding check fails


def test_misuse_is_a_usage_error() -> None:
    with pytest.raises(UnknownCipher):
        Encryptor("", Cipher.AES_128_CBC)
    with pytest.raises(UnknownCipher):
        Encryptor("k", Cipher.NONE)
    with pytest.raises(UnknownCipher):
        Cipher.from_name("AES-128-CBC")  # names are case-sensitive, as in protobuf_comm
    with pytest.raises(UnknownCipher):
        Encryptor("k").encrypt(b"x", iv=b"short")
