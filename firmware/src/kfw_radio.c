/*
 * kfw_radio.c - the radio task: header check, Hsiao (48, 32) SEC-DED slot decoding, and taking
 * this robot's command from a 32-byte packet (docs/radio.md; Python reference framework/radio/).
 */
#include "kickoff_fw.h"

/*
 * Parity-check columns of codeword bits 0..47 (docs/radio.md section 6). Data bit j = 16 f + i
 * has ones in rows (i + o) mod 16 for the offsets o of its family: {0, 1, 3} for f = 0 and
 * {0, 4, 9} for f = 1; check bit i (codeword bit 32 + i) is the unit vector 1 << i. The host test
 * compares every entry with the `column` records of framework/radio/radio_vectors.txt.
 */
static const uint16_t k_columns[48] = {
    0x000B, 0x0016, 0x002C, 0x0058, 0x00B0, 0x0160, 0x02C0, 0x0580,
    0x0B00, 0x1600, 0x2C00, 0x5800, 0xB000, 0x6001, 0xC002, 0x8005,
    0x0211, 0x0422, 0x0844, 0x1088, 0x2110, 0x4220, 0x8440, 0x0881,
    0x1102, 0x2204, 0x4408, 0x8810, 0x1021, 0x2042, 0x4084, 0x8108,
    0x0001, 0x0002, 0x0004, 0x0008, 0x0010, 0x0020, 0x0040, 0x0080,
    0x0100, 0x0200, 0x0400, 0x0800, 0x1000, 0x2000, 0x4000, 0x8000,
};

uint16_t kfw_ecc_column(unsigned bit)
{
    return bit < 48u ? k_columns[bit] : 0u;
}

uint16_t kfw_ecc_check_word(uint32_t data)
{
    /* The code is linear: the check word is the XOR of the columns of the set data bits. */
    uint16_t check = 0u;
    unsigned bit;
    for (bit = 0u; bit < 32u; ++bit) {
        if ((data >> bit) & 1u) {
            check ^= k_columns[bit];
        }
    }
    return check;
}

static void fields_from_word(uint32_t word, kfw_slot_fields *fields)
{
    unsigned omega = (word >> 8) & 0xFFu;
    unsigned switches = word & 0xFFu;
    int signed_omega = omega >= 128u ? (int)omega - 256 : (int)omega;
    if (signed_omega < -127) {
        signed_omega = -127; /* 0x80 is never sent; read it as -127 so negation cannot overflow */
    }
    fields->speed = (uint8_t)(word >> 24);
    fields->direction = (uint8_t)((word >> 16) & 0xFFu);
    fields->omega = (int8_t)signed_omega;
    fields->kick_mode = (uint8_t)(switches >> 6);
    fields->kick_power = (uint8_t)((switches >> 2) & 0x0Fu);
    fields->dribble_mode = (uint8_t)(switches & 0x03u);
}

kfw_slot_status kfw_decode_slot(const uint8_t slot[6], kfw_slot_fields *fields,
                                int *corrected_bit)
{
    uint16_t check = (uint16_t)((unsigned)slot[0] << 8 | slot[1]);
    uint32_t word = (uint32_t)slot[2] << 24 | (uint32_t)slot[3] << 16 | (uint32_t)slot[4] << 8
                    | (uint32_t)slot[5];
    /* The syndrome depends only on the error pattern, never on the data. */
    uint16_t syndrome = (uint16_t)(kfw_ecc_check_word(word) ^ check);
    kfw_slot_status status = KFW_SLOT_OK;
    int bit = -1;
    if (syndrome != 0u) {
        unsigned n;
        status = KFW_SLOT_REJECTED;
        for (n = 0u; n < 48u; ++n) {
            if (k_columns[n] == syndrome) {
                status = KFW_SLOT_CORRECTED;
                bit = (int)n;
                if (n < 32u) {
                    word ^= (uint32_t)1u << n; /* a data bit was wrong: flip it back */
                }
                break;
            }
        }
    }
    if (corrected_bit != NULL) {
        *corrected_bit = bit;
    }
    if (fields != NULL) {
        if (status == KFW_SLOT_REJECTED) {
            word = 0u;
        }
        fields_from_word(word, fields);
    }
    return status;
}

/* Low nibble of header byte 1 for high nibble u: the complement of u when u has an even number
 * of ones, u itself when odd (an extended Hamming (8, 4) code shifted by 0xF). */
static unsigned header_check(unsigned nibble)
{
    unsigned ones = (nibble & 1u) + ((nibble >> 1) & 1u) + ((nibble >> 2) & 1u)
                    + ((nibble >> 3) & 1u);
    return (ones & 1u) ? nibble : (~nibble & 0x0Fu);
}

int kfw_decode_header(const uint8_t bytes[2], kfw_header *header)
{
    unsigned high = (unsigned)bytes[1] >> 4;
    if (bytes[0] != KFW_SYNC) {
        return 0;
    }
    if ((bytes[1] & 0x0Fu) != header_check(high)) {
        return 1;
    }
    if (header != NULL) {
        header->team = (uint8_t)(high >> 3);
        header->page = (uint8_t)((high >> 2) & 1u);
        header->sequence = (uint8_t)(high & 3u);
    }
    return -1;
}

kfw_rx_result kfw_radio_receive(const kfw_law *law, kfw_robot *robot, const uint8_t *bytes,
                                size_t length, uint32_t tick)
{
    kfw_header header;
    kfw_slot_fields fields;
    unsigned page, slot;
    if (bytes == NULL || length != KFW_PACKET_SIZE) {
        return KFW_RX_BAD_LENGTH;
    }
    switch (kfw_decode_header(bytes, &header)) {
    case 0:
        return KFW_RX_BAD_SYNC;
    case 1:
        return KFW_RX_BAD_HEADER;
    default:
        break;
    }
    if (header.team != robot->team) {
        return KFW_RX_OTHER_TEAM;
    }
    /* Slot k of page p carries robot number 5 p + k + 1. */
    page = (unsigned)(robot->number - 1u) / KFW_SLOTS_PER_PACKET;
    slot = (unsigned)(robot->number - 1u) % KFW_SLOTS_PER_PACKET;
    if (robot->number == 0u || header.page != page) {
        return KFW_RX_OTHER_PAGE;
    }
    if (kfw_decode_slot(bytes + 2u + KFW_SLOT_SIZE * slot, &fields, NULL) == KFW_SLOT_REJECTED) {
        return KFW_RX_SLOT_REJECTED;
    }
    /* Decoding is the reverse of the quantisation (docs/radio.md section 5). */
    (void)kfw_set_command(law, robot, (float)fields.speed / 62.5f,
                          (float)fields.direction * (6.28318530717958648f / 256.0f),
                          (float)fields.omega / 10.0f, tick);
    kfw_set_kick(law, robot, fields.kick_mode, fields.kick_power);
    return KFW_RX_ACCEPTED;
}
