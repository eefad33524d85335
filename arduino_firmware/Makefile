# The vehicle firmware built with the Debian AVR toolchain (what CI uses; PlatformIO users see
# platformio.ini). `make` builds both boards, each as the three-ranger vehicle (uno, mega) and
# with the side ranger pair (uno-side, mega-side: UGV_SIDE_RANGERS=1), prints flash/RAM of each
# and checks the size budget; `make native-test` builds and runs the host tests of both
# variants; `make simavr` builds the simavr scenario harness and the firmware-in-the-loop
# harness. Everything lands under build/.
#
# apt-get install -y --no-install-recommends gcc-avr avr-libc arduino-core-avr \
#     simavr libsimavr-dev libelf-dev doctest-dev

ARDUINO_AVR ?= /usr/share/arduino/hardware/arduino/avr
CORE_DIR    := $(ARDUINO_AVR)/cores/arduino
WIRE_DIR    := $(ARDUINO_AVR)/libraries/Wire/src
BUILD       ?= build
VECTORS     ?= ../protocol/vectors.txt

CC_AVR  := avr-gcc
CXX_AVR := avr-g++
AR_AVR  := avr-gcc-ar
OBJCOPY := avr-objcopy
SIZE    := avr-size
HOSTCXX ?= g++
HOSTCC  ?= gcc

# Size budget on the Uno (the tighter board): flash available beside the 512-byte optiboot.
UNO_FLASH_BYTES := 32256
UNO_RAM_BYTES   := 2048
MEGA_FLASH_BYTES := 253952
MEGA_RAM_BYTES   := 8192
FLASH_BUDGET_PCT := 75
RAM_BUDGET_PCT   := 60

# Hardware-independent modules (also compiled for the host tests) and the AVR glue.
PORTABLE_SRCS := crc16.cpp protocol.cpp line_reader.cpp ranger_logic.cpp firmware.cpp
AVR_SRCS      := main.cpp hal_avr.cpp boot_store_avr.cpp motors_avr.cpp compass_avr.cpp encoders_avr.cpp \
                 rangers_avr.cpp
OUR_SRCS      := $(PORTABLE_SRCS) $(AVR_SRCS)
HEADERS       := $(wildcard src/*.h)

CORE_C   := $(wildcard $(CORE_DIR)/*.c) $(WIRE_DIR)/utility/twi.c
CORE_CXX := $(wildcard $(CORE_DIR)/*.cpp) $(WIRE_DIR)/Wire.cpp
CORE_S   := $(wildcard $(CORE_DIR)/*.S)

OPT      := -Os -flto -ffunction-sections -fdata-sections
DEFS      = -mmcu=$(MCU) -DF_CPU=16000000L -DARDUINO=10807 -DARDUINO_ARCH_AVR -D$(BOARD_DEF) \
            -DDECIMAL_DIG=__DECIMAL_DIG__ -DSERIAL_TX_BUFFER_SIZE=128 $(OPTION_DEFS) $(CPPFLAGS_EXTRA)
INCS      = -I$(CORE_DIR) -I$(ARDUINO_AVR)/variants/$(VARIANT) -I$(WIRE_DIR) -Isrc
CXXSTD   := -std=gnu++14 -fno-exceptions -fno-threadsafe-statics -fno-rtti
# Our sources: every warning is an error. The Arduino core and Wire are not ours: they build
# with the Arduino IDE's default warning level (-w), so any warning printed is one of ours.
OUR_WARN := -Wall -Wextra -Werror
CORE_WARN := -w

.PHONY: all uno mega uno-side mega-side board native-test simavr clean
all: uno mega uno-side mega-side

UNO_BOARD  := MCU=atmega328p VARIANT=standard BOARD_DEF=ARDUINO_AVR_UNO \
              FLASH_BYTES=$(UNO_FLASH_BYTES) RAM_BYTES=$(UNO_RAM_BYTES) CHECK_BUDGET=1
MEGA_BOARD := MCU=atmega2560 VARIANT=mega BOARD_DEF=ARDUINO_AVR_MEGA2560 \
              FLASH_BYTES=$(MEGA_FLASH_BYTES) RAM_BYTES=$(MEGA_RAM_BYTES) CHECK_BUDGET=0
SIDE_RANGERS := OPTION_DEFS=-DUGV_SIDE_RANGERS=1

uno:
	@$(MAKE) --no-print-directory board BOARD=uno $(UNO_BOARD)
mega:
	@$(MAKE) --no-print-directory board BOARD=mega $(MEGA_BOARD)
uno-side:
	@$(MAKE) --no-print-directory board BOARD=uno-side $(UNO_BOARD) $(SIDE_RANGERS)
mega-side:
	@$(MAKE) --no-print-directory board BOARD=mega-side $(MEGA_BOARD) $(SIDE_RANGERS)

ifdef BOARD
OUT       := $(BUILD)/$(BOARD)
CORE_OBJS := $(patsubst $(CORE_DIR)/%,$(OUT)/core/%.o,$(filter $(CORE_DIR)/%,$(CORE_C) $(CORE_CXX) $(CORE_S))) \
             $(OUT)/core/Wire.cpp.o $(OUT)/core/twi.c.o
OUR_OBJS  := $(patsubst %,$(OUT)/obj/%.o,$(OUR_SRCS))
ELF       := $(OUT)/ugv-fw-$(BOARD).elf

board: $(ELF) $(OUT)/ugv-fw-$(BOARD).hex
	@set -e; text=$$($(SIZE) -A $(ELF) | awk '$$1==".text"{t=$$2} $$1==".data"{d=$$2} END{print t+d}'); \
	ram=$$($(SIZE) -A $(ELF) | awk '$$1==".data"||$$1==".bss"||$$1==".noinit"{r+=$$2} END{print r}'); \
	fp=$$((text * 100 / $(FLASH_BYTES))); rp=$$((ram * 100 / $(RAM_BYTES))); \
	echo "size $(BOARD): flash $$text / $(FLASH_BYTES) bytes ($$fp %), RAM $$ram / $(RAM_BYTES) bytes ($$rp %)"; \
	if [ "$(CHECK_BUDGET)" = 1 ]; then \
	  if [ $$((text * 100)) -gt $$(($(FLASH_BUDGET_PCT) * $(FLASH_BYTES))) ] || \
	     [ $$((ram * 100)) -gt $$(($(RAM_BUDGET_PCT) * $(RAM_BYTES))) ]; then \
	    echo "size $(BOARD): OVER BUDGET (limits $(FLASH_BUDGET_PCT) % flash, $(RAM_BUDGET_PCT) % RAM)"; exit 1; \
	  else echo "size $(BOARD): within budget ($(FLASH_BUDGET_PCT) % flash, $(RAM_BUDGET_PCT) % RAM)"; fi; \
	fi

$(OUT)/core/%.c.o: $(CORE_DIR)/%.c
	@mkdir -p $(@D)
	$(CC_AVR) -c $(OPT) $(CORE_WARN) -std=gnu11 $(DEFS) $(INCS) $< -o $@
$(OUT)/core/%.cpp.o: $(CORE_DIR)/%.cpp
	@mkdir -p $(@D)
	$(CXX_AVR) -c $(OPT) $(CORE_WARN) $(CXXSTD) $(DEFS) $(INCS) $< -o $@
$(OUT)/core/%.S.o: $(CORE_DIR)/%.S
	@mkdir -p $(@D)
	$(CC_AVR) -c -x assembler-with-cpp $(DEFS) $(INCS) $< -o $@
$(OUT)/core/Wire.cpp.o: $(WIRE_DIR)/Wire.cpp
	@mkdir -p $(@D)
	$(CXX_AVR) -c $(OPT) $(CORE_WARN) $(CXXSTD) $(DEFS) $(INCS) $< -o $@
$(OUT)/core/twi.c.o: $(WIRE_DIR)/utility/twi.c
	@mkdir -p $(@D)
	$(CC_AVR) -c $(OPT) $(CORE_WARN) -std=gnu11 $(DEFS) $(INCS) $< -o $@

$(OUT)/core.a: $(CORE_OBJS)
	@rm -f $@
	$(AR_AVR) rcs $@ $^

$(OUT)/obj/%.cpp.o: src/%.cpp $(HEADERS)
	@mkdir -p $(@D)
	$(CXX_AVR) -c $(OPT) $(OUR_WARN) $(CXXSTD) $(DEFS) $(INCS) $< -o $@

$(ELF): $(OUR_OBJS) $(OUT)/core.a
	$(CC_AVR) -mmcu=$(MCU) $(OPT) -fuse-linker-plugin $(OUR_WARN) -Wl,--gc-sections \
	    $(OUR_OBJS) $(OUT)/core.a -lm -o $@

$(OUT)/ugv-fw-$(BOARD).hex: $(ELF)
	$(OBJCOPY) -O ihex -R .eeprom $< $@
endif

# Host tests: the portable modules and the doctest suite under test/test_native, with g++,
# once for each variant of the firmware (three rangers; with the side pair).
NATIVE_OUT  := $(BUILD)/native
NATIVE_BIN  := $(NATIVE_OUT)/firmware_tests
NATIVE_SIDE := $(NATIVE_OUT)/firmware_tests_side
TEST_SRCS   := $(wildcard test/test_native/*.cpp)
TEST_HDRS   := $(wildcard test/test_native/*.h)
$(NATIVE_SIDE): NATIVE_DEFS := -DUGV_SIDE_RANGERS=1
$(NATIVE_BIN) $(NATIVE_SIDE): $(addprefix src/,$(PORTABLE_SRCS)) $(TEST_SRCS) $(HEADERS) $(TEST_HDRS)
	@mkdir -p $(@D)
	@test -f /usr/include/doctest/doctest.h || { echo "doctest.h missing: apt-get install -y doctest-dev"; exit 1; }
	$(HOSTCXX) -std=c++17 -O1 -g -Wall -Wextra -Werror $(NATIVE_DEFS) -Isrc -Itest/test_native \
	    $(addprefix src/,$(PORTABLE_SRCS)) $(TEST_SRCS) -o $@
native-test: $(NATIVE_BIN) $(NATIVE_SIDE)
	$(NATIVE_BIN) --vectors=$(VECTORS)
	$(NATIVE_SIDE) --vectors=$(VECTORS)

# simavr harness: the scenarios of tools/simavr/smoke.c on either board's ELF.
SIMAVR_BIN   := $(BUILD)/simavr/smoke
SIMAVR_PARTS := tools/simavr/parts.c tools/simavr/parts.h
SIMAVR_FLAGS := -std=gnu11 -O2 -Wall -Wextra -Werror -I/usr/include/simavr
SIMAVR_LIBS  := -lsimavr -lsimavrparts -lelf -lm
$(SIMAVR_BIN): tools/simavr/smoke.c $(SIMAVR_PARTS)
	@mkdir -p $(@D)
	@test -f /usr/include/simavr/sim_avr.h || { echo "simavr headers missing: apt-get install -y simavr libsimavr-dev libelf-dev"; exit 1; }
	$(HOSTCC) $(SIMAVR_FLAGS) tools/simavr/smoke.c tools/simavr/parts.c -o $@ $(SIMAVR_LIBS)
# Firmware in the loop (tools/simavr/fil.c, CHANNEL.md).
FIL_BIN := $(BUILD)/simavr/fil
$(FIL_BIN): tools/simavr/fil.c tools/simavr/fil_channel.h $(SIMAVR_PARTS)
	@mkdir -p $(@D)
	$(HOSTCC) $(SIMAVR_FLAGS) tools/simavr/fil.c tools/simavr/parts.c -o $@ $(SIMAVR_LIBS)
simavr: $(SIMAVR_BIN) $(FIL_BIN) all

clean:
	rm -rf $(BUILD)
