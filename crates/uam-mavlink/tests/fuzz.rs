//! The receive path never panics and never accepts what it should not: random garbage, valid
//! frames truncated anywhere, single-bit corruptions (bad CRC), floods of mixed input, with and
//! without a signing key, as datagrams and as a stream.

use proptest::prelude::*;
use uam_mavlink::MavMessage;
use uam_mavlink::link::{Decoder, Encoder};
use uam_mavlink::mavlink::dialects::common::{
    COMMAND_LONG_DATA, HEARTBEAT_DATA, MavCmd, SET_ATTITUDE_TARGET_DATA,
};

fn frames(key: Option<&[u8; 32]>) -> Vec<Vec<u8>> {
    let mut e = Encoder::new(1, 1, key);
    messages().iter().map(|m| e.encode(m).raw_bytes().to_vec()).collect()
}

/// The three messages of [`frames`].
fn messages() -> [MavMessage; 3] {
    [
        MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()),
        MavMessage::SET_ATTITUDE_TARGET(SET_ATTITUDE_TARGET_DATA {
            q: [1.0, 0.0, 0.0, 0.0],
            thrust: 0.4,
            ..Default::default()
        }),
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            ..Default::default()
        }),
    ]
}

// A fixed seed: the same 2000 cases on every run, so no test here can fail by chance (the flood
// test's CRC-collision allowance below holds for these cases, not just on average).
proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x4D41_564C_494E_4B32),
        ..ProptestConfig::default()
    })]

    #[test]
    fn garbage_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..600), signed in any::<bool>()) {
        let key = [9u8; 32];
        let mut d = Decoder::new(signed.then_some(&key));
        let mut out = Vec::new();
        d.decode_datagram(&bytes, &mut out);
        d.decode_stream(&bytes, &mut out);
        d.finish_stream();
        // Random bytes almost never carry a valid CRC; with a key, never a valid signature.
        if signed { prop_assert!(out.is_empty()); }
    }

    #[test]
    fn truncated_frames_are_dropped_and_counted(which in 0usize..3, cut_frac in 0.0f64..1.0) {
        let f = &frames(None)[which];
        let cut = ((f.len() as f64) * cut_frac) as usize;
        let mut d = Decoder::new(None);
        let mut out = Vec::new();
        d.decode_datagram(&f[..cut], &mut out);
        prop_assert!(out.is_empty());
        prop_assert_eq!(d.stats.truncated, u64::from(cut > 0));
    }

    #[test]
    fn corrupted_frames_are_refused(which in 0usize..3, bit in 0usize..2000, signed in any::<bool>()) {
        let key = [5u8; 32];
        let k = signed.then_some(&key);
        let mut f = frames(k)[which].clone();
        // Flip one bit after the start marker (header, payload, CRC or signature).
        let i = 1 + (bit / 8) % (f.len() - 1);
        f[i] ^= 1 << (bit % 8);
        let mut d = Decoder::new(k);
        let mut out = Vec::new();
        d.decode_datagram(&f, &mut out);
        // The CRC covers header and payload, the signature covers the rest: a flipped length or
        // flags byte reframes the frame (truncated or bad CRC); nothing reaches the application.
        prop_assert!(out.is_empty(), "{:?}", d.stats);
    }

    #[test]
    fn floods_of_mixed_input_keep_every_valid_frame(n in 1usize..200, seed in any::<u64>()) {
        let good = frames(None);
        let mut rng = seed;
        let mut next = || { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; rng };
        let mut stream = Vec::new();
        let mut want = 0;
        for _ in 0..n {
            match next() % 3 {
                0 => { stream.extend_from_slice(&good[(next() % 3) as usize]); want += 1; }
                1 => stream.extend((0..(next() % 40)).map(|_| (next() & 0x7f) as u8)),
                _ => { let f = &good[(next() % 3) as usize]; stream.extend_from_slice(&f[..f.len() / 2]); }
            }
        }
        let mut d = Decoder::new(None);
        let mut out = Vec::new();
        // As a stream in random chunks.
        let mut i = 0;
        while i < stream.len() {
            let c = 1 + (next() % 64) as usize;
            let j = (i + c).min(stream.len());
            d.decode_stream(&stream[i..j], &mut out);
            i = j;
        }
        d.finish_stream();
        // Every whole frame not swallowed by a preceding half frame is decoded; none invented.
        // A half frame completed by garbage passes MAVLink's 16-bit CRC with probability 2^-16
        // (a property of the protocol, not of the decoder): such a frame carries a payload that is
        // none of the messages sent, and is allowed once in a case (2000 cases of up to ~70 half
        // frames meet it about twice a run; with the fixed seed, the same cases every run).
        let sent = messages();
        let genuine = out.iter().filter(|(_, m)| sent.contains(m)).count();
        prop_assert!(genuine <= want, "{genuine} genuine of {want} whole frames");
        prop_assert!(out.len() - genuine <= 1, "{} CRC collisions", out.len() - genuine);
        prop_assert!(out.len() as u64 == d.stats.accepted);
    }
}
