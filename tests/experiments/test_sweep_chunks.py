"""A sweep's tasks in whole blocks of the plant's vector lanes (balanced_chunks(block=))."""

import pytest

from uwsnake.experiments.sweep.run import balanced_chunks


@pytest.mark.parametrize(
    ("count", "batch", "workers", "sizes"),
    [
        (200, 32, 2, [32] + [24] * 7),  # 25 blocks in 8 chunks (a multiple of the workers)
        (1000, 32, 2, [32] * 29 + [24] * 3),
        (70, 32, 2, [24, 16, 16, 14]),  # the last chunk takes the remainder
        (33, 32, 2, [17, 16]),  # fewer than four blocks per worker: as without blocks
        (100, 4, 2, [4] * 22 + [3] * 4),  # batches smaller than a block: as without blocks
    ],
)
def test_chunks_are_whole_blocks_of_8_in_order(count, batch, workers, sizes):
    indices = list(range(7, 7 + count))
    chunks = balanced_chunks(indices, batch, workers=workers, block=8)
    assert [len(chunk) for chunk in chunks] == sizes
    assert [i for chunk in chunks for i in chunk] == indices
    assert len(chunks) % workers == 0 or len(chunks) == count


def test_block_one_is_the_plain_split():
    indices = list(range(200))
    assert balanced_chunks(indices, 25, workers=2, block=1) == balanced_chunks(
        indices, 25, workers=2
    )
