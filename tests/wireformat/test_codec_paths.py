"""The codec's and the crypto's less travelled paths: a codec's own registry, its crypto
settings as a transport reads them, an encrypted frame of an unknown type, the errors for keys
that are not keys, and random IVs past the encryptor's pool and mixed with given IVs."""

from __future__ import annotations

import pytest

from wireformat.codec import CryptoSettings, MessageCodec
from wireformat.crypto import Cipher, Decryptor, Encryptor, derive_key
from wireformat.errors import ProtocolError, UnknownCipher, UnknownMessageType
from wireformat.msgs.llsf_msgs import BeaconSignal_pb2, GameState_pb2
from wireformat.registry import MessageRegistry

KEY = CryptoSettings("randomkey", Cipher.AES_128_CBC)


def _beacon() -> BeaconSignal_pb2.BeaconSignal:
    b = BeaconSignal_pb2.BeaconSignal(number=1, team_name="Carologistics", peer_name="R1", seq=7)
    b.time.sec, b.time.nsec = 12, 0
    return b


def test_a_codec_decodes_with_its_own_registry() -> None:
    frame = MessageCodec().encode(_beacon())
    assert MessageCodec().decode(frame) == _beacon()
    only_game_state = MessageCodec(MessageRegistry([GameState_pb2.GameState]))
    with pytest.raises(UnknownMessageType):
        only_game_state.decode(frame)


def test_the_crypto_settings_a_transport_reads_follow_set_crypto() -> None:
    codec = MessageCodec()
    assert codec.crypto == CryptoSettings() and not codec.crypto.enabled
    codec.set_crypto(KEY)
    assert codec.crypto is KEY and codec.crypto.enabled
    codec.set_crypto(CryptoSettings())
    assert not codec.crypto.enabled


def test_an_encrypted_frame_of_an_unknown_type_is_a_protocol_error() -> None:
    frame = MessageCodec(crypto=KEY).encode(_beacon())
    receiver = MessageCodec(MessageRegistry([GameState_pb2.GameState]), crypto=KEY)
    with pytest.raises(UnknownMessageType):
        receiver.decode(frame)
    assert MessageCodec(crypto=KEY).decode(frame) == _beacon()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: derive_key("randomkey", Cipher.NONE), "cipher 'none' has no key"),
        (lambda: Decryptor(""), "an empty key string means 'encryption off', not a key"),
        (
            lambda: Encryptor("randomkey", Cipher.NONE),
            "an Encryptor needs a real cipher; use no encryptor for plaintext",
        ),
        (
            lambda: Encryptor("", Cipher.AES_128_CBC),
            "an empty key string means 'encryption off', not a key",
        ),
    ],
)
def test_keys_that_are_not_keys_are_refused_saying_why(make: object, message: str) -> None:
    with pytest.raises(UnknownCipher) as refused:
        make()  # type: ignore[operator]
    assert str(refused.value) == message


def test_random_ivs_past_the_pool_and_mixed_with_given_ivs_all_decrypt() -> None:
    encryptor, decryptor = Encryptor("randomkey", Cipher.AES_128_CBC), Decryptor("randomkey")
    cipher_id = int(Cipher.AES_128_CBC)
    for i in range(600):  # more frames than the pool of 256 random IVs holds
        plaintext = f"frame {i}".encode() * (1 + i % 3)
        if i % 5 == 4:  # now and then a given IV on the same encryptor, then random again
            body = encryptor.encrypt(plaintext, iv=bytes(range(i % 7, i % 7 + 16)))
        else:
            body = encryptor.encrypt(plaintext)
        assert decryptor.decrypt(cipher_id, body) == plaintext, i


def test_a_protocol_error_is_what_bad_input_raises() -> None:
    with pytest.raises(ProtocolError):
        MessageCodec(crypto=KEY).decode(b"\x02\x02\x00\x00" + bytes(40))


def test_a_key_given_as_bytes_is_the_same_key_as_its_string() -> None:
    for cipher in (Cipher.AES_128_ECB, Cipher.AES_128_CBC, Cipher.AES_256_ECB, Cipher.AES_256_CBC):
        assert derive_key(b"randomkey", cipher) == derive_key("randomkey", cipher)
        assert len(derive_key(b"randomkey", cipher)) == cipher.key_len
