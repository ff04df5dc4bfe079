"""The long-lived-context CBC tricks produce standard AES-CBC, checked against a reference.

The reference is written from wire-spec.md section 3 with ``cryptography`` and ``hashlib`` only:
it shares no code with wireformat.crypto (key derivation, padding), so one mistake cannot hide
in both.
"""

from __future__ import annotations

import hashlib

import pytest
from cryptography.hazmat.primitives import padding
from cryptography.hazmat.primitives.ciphers import Cipher as AesCipher
from cryptography.hazmat.primitives.ciphers import algorithms, modes
from hypothesis import given
from hypothesis import strategies as st

from wireformat.crypto import Cipher, Decryptor, Encryptor, iv_from_counter
from wireformat.errors import DecryptionError, UnknownCipher

CBC = [Cipher.AES_128_CBC, Cipher.AES_256_CBC]
ECB = [Cipher.AES_128_ECB, Cipher.AES_256_ECB]
#: wire-spec 3.1: key length of each cipher id (the reference does not ask the product).
KEY_BYTES = {1: 16, 2: 16, 3: 32, 4: 32}


def spec_key(key: str, cipher_id: int) -> bytes:
    """wire-spec 3.2: SHA-256 applied 8 times to the key string's bytes, then truncated."""
    digest = key.encode()
    for _ in range(8):
        digest = hashlib.sha256(digest).digest()
    return digest[: KEY_BYTES[cipher_id]]


def spec_context(cipher_id: int, key: str, iv: bytes | None) -> AesCipher[modes.Mode]:
    mode: modes.Mode = modes.ECB() if iv is None else modes.CBC(iv)
    return AesCipher(algorithms.AES(spec_key(key, cipher_id)), mode)


def reference_decrypt(cipher_id: int, key: str, body: bytes) -> bytes:
    """Textbook decryption with a new context per frame (IV = the body's first block for CBC)."""
    cbc = cipher_id in (2, 4)
    ctx = spec_context(cipher_id, key, body[:16] if cbc else None).decryptor()
    padded = ctx.update(body[16:] if cbc else body) + ctx.finalize()
    unpadder = padding.PKCS7(128).unpadder()
    return unpadder.update(padded) + unpadder.finalize()


def reference_encrypt(cipher_id: int, key: str, iv: bytes, plaintext: bytes) -> bytes:
    padder = padding.PKCS7(128).padder()
    padded = padder.update(plaintext) + padder.finalize()
    ctx = spec_context(cipher_id, key, iv).encryptor()
    return iv + ctx.update(padded) + ctx.finalize()


def raw_body(cipher_id: int, key: str, padded: bytes) -> bytes:
    """A frame body whose decrypted plaintext is exactly ``padded`` (no padding added)."""
    iv = bytes(range(16)) if cipher_id in (2, 4) else None
    ctx = spec_context(cipher_id, key, iv).encryptor()
    return (iv or b"") + ctx.update(padded) + ctx.finalize()


def test_reference_key_matches_the_spec_example() -> None:
    # wire-spec 3.2 and 3.3 examples: the reference itself is checked against the spec's numbers.
    digest = "16cf20322cb9067a2b072bfe210e6fb903eef057189c24928520ec857c3e0a09"
    assert spec_key("randomkey", 4).hex() == digest
    assert spec_key("randomkey", 2).hex() == digest[:32]
    assert iv_from_counter(1).hex() == "7c9fa136d4413fa6173637e883b6998d"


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
        assert reference_decrypt(cipher.value, key, body) == plaintext
        assert decryptor.decrypt(cipher, body) == plaintext
        if cipher.uses_iv and iv is not None:
            assert body == reference_encrypt(cipher.value, key, iv, plaintext)


def test_random_ivs_differ_and_counter_ivs_follow_the_cpp_scheme() -> None:
    encryptor = Encryptor("randomkey", Cipher.AES_128_CBC)
    decryptor = Decryptor("randomkey")
    bodies = [encryptor.encrypt(b"same plaintext") for _ in range(600)]
    assert len({body[:16] for body in bodies}) == 600  # crosses the IV pool refills too
    assert all(decryptor.decrypt(2, body) == b"same plaintext" for body in bodies)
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
    # Names are case-sensitive, as in protobuf_comm; the error lists the names that work.
    known = "known: none, aes-128-ecb, aes-128-cbc, aes-256-ecb, aes-256-cbc"
    with pytest.raises(UnknownCipher, match=f"^unknown cipher 'AES-128-CBC'; {known}$"):
        Cipher.from_name("AES-128-CBC")
    with pytest.raises(
        UnknownCipher, match=r"^this encryptor uses random IVs; give counter_seed for C\+\+ IVs$"
    ):
        Encryptor("k").next_iv()
    with pytest.raises(UnknownCipher):
        Encryptor("k").encrypt(b"x", iv=b"short")


@pytest.mark.parametrize("cipher", CBC + ECB)
@pytest.mark.parametrize("n", range(1, 17))
def test_padding_of_every_length_is_accepted_and_stripped(cipher: Cipher, n: int) -> None:
    message = b"m" * (32 - n)
    body = raw_body(cipher.value, "randomkey", message + bytes((n,)) * n)
    assert Decryptor("randomkey").decrypt(cipher, body) == message


@pytest.mark.parametrize("cipher", CBC + ECB)
@pytest.mark.parametrize("n", range(2, 17))
def test_bad_padding_with_a_valid_last_byte_is_rejected(cipher: Cipher, n: int) -> None:
    # The last byte says n bytes of padding, but the byte before it is not n: PKCS#7 says the
    # whole padding must be n copies of n (corrupt ciphertext or a wrong key).
    padded = b"m" * (32 - n) + bytes((n,)) * (n - 2) + bytes((n ^ 0x40, n))
    with pytest.raises(DecryptionError):
        Decryptor("randomkey").decrypt(cipher, raw_body(cipher.value, "randomkey", padded))


@pytest.mark.parametrize("cipher", CBC + ECB)
@pytest.mark.parametrize("last", [0, 17, 255])
def test_a_last_byte_outside_1_to_16_is_rejected(cipher: Cipher, last: int) -> None:
    padded = bytes((last,)) * 32
    with pytest.raises(DecryptionError):
        Decryptor("randomkey").decrypt(cipher, raw_body(cipher.value, "randomkey", padded))


def test_decryption_errors_say_what_is_wrong() -> None:
    d = Decryptor("randomkey")
    cbc = Encryptor("randomkey").encrypt(b"hello")
    cases = [
        (9, cbc, "unknown cipher id 9"),
        (0, cbc, "cipher id 0 is not encrypted"),
        (2, cbc[:-1], "CBC body is not an IV plus a whole number of blocks"),
        (2, cbc[:16], "CBC body is not an IV plus a whole number of blocks"),
        (1, b"", "ciphertext is not a whole number of blocks"),
        (1, bytes(17), "ciphertext is not a whole number of blocks"),
        (
            2,
            cbc[:16] + raw_body(2, "randomkey", bytes(16))[16:],
            r"bad PKCS#7 padding \(wrong key\?\)",
        ),
    ]
    for cipher_id, body, text in cases:
        with pytest.raises(DecryptionError, match=f"^{text}$"):
            d.decrypt(cipher_id, body)
    with pytest.raises(UnknownCipher, match=r"^a CBC IV has 16 bytes, got 5$"):
        Encryptor("k").encrypt(b"x", iv=b"short")
