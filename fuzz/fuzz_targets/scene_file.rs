#![no_main]
// cargo +nightly fuzz run scene_file    (the corpus in fuzz/corpus/scene_file is replayed by
// crates/core/tests/fuzz_corpus.rs on stable)
libfuzzer_sys::fuzz_target!(|data: &[u8]| lumivol_core::fuzz_entry::scene_file(data));
