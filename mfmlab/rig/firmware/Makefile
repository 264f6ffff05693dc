# mfmrig firmware (ATmega328P @ 16 MHz, bare avr-libc) and its simavr harness.
#
#   make all        build/mfmrig.elf, build/mfmrig.hex, build/mfmrig-sim (the harness)
#   make firmware   only the firmware
#   make harness    only the harness (needs libsimavr-dev)
#   make hash       print the build hash
#   make flash PORT=/dev/ttyACM0   (avrdude, Arduino bootloader at 115200 baud)
#
# The build is reproducible: no dates or paths are embedded; BUILD_HASH is the first 12 hex
# digits of the SHA-256 of the sources (sorted by name) and the compiler flags, passed as
# -DBUILD_HASH and returned by the INFO command.

MCU     := atmega328p
F_CPU   := 16000000UL
CC      := avr-gcc
OBJCOPY := avr-objcopy
SIZE    := avr-size
HOSTCC  ?= cc
BUILD   := build

SRCS    := $(sort $(wildcard src/*.c))
HDRS    := $(sort $(wildcard src/*.h))
CFLAGS  := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -std=gnu99 -Wall -Wextra -Werror -ffunction-sections -fdata-sections
LDFLAGS := -mmcu=$(MCU) -Wl,--gc-sections
BUILD_HASH := $(shell cat $(SRCS) $(HDRS) | { cat; echo '$(CFLAGS)'; } | sha256sum | cut -c1-12)

HARNESS_CFLAGS := -O2 -Wall -Wextra -std=gnu99 -I/usr/include/simavr
HARNESS_LIBS   := -lsimavr -lutil -lm

.PHONY: all firmware harness hash flash clean

all: firmware harness

firmware: $(BUILD)/mfmrig.elf $(BUILD)/mfmrig.hex $(BUILD)/BUILD_HASH

SIMAVR_HEADER := $(wildcard /usr/include/simavr/sim_avr.h)
ifneq ($(SIMAVR_HEADER),)
harness: $(BUILD)/mfmrig-sim
else
harness:
	@echo "harness: libsimavr-dev is not installed (no /usr/include/simavr/sim_avr.h); the simavr tests will skip"
endif

hash:
	@echo $(BUILD_HASH)

$(BUILD):
	mkdir -p $@

$(BUILD)/BUILD_HASH: $(SRCS) $(HDRS) Makefile | $(BUILD)
	echo $(BUILD_HASH) > $@

$(BUILD)/mfmrig.elf: $(SRCS) $(HDRS) Makefile | $(BUILD)
	$(CC) $(CFLAGS) -DBUILD_HASH='"$(BUILD_HASH)"' $(SRCS) $(LDFLAGS) -o $@
	@$(SIZE) $@
	@echo "firmware build hash $(BUILD_HASH)"

$(BUILD)/mfmrig.hex: $(BUILD)/mfmrig.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

$(BUILD)/mfmrig-sim: harness/mfmrig_sim.c Makefile | $(BUILD)
	$(HOSTCC) $(HARNESS_CFLAGS) $< -o $@ $(HARNESS_LIBS)

PORT ?= /dev/ttyACM0
flash: $(BUILD)/mfmrig.hex
	avrdude -p m328p -c arduino -b 115200 -P $(PORT) -U flash:w:$(BUILD)/mfmrig.hex:i

clean:
	rm -rf $(BUILD)
