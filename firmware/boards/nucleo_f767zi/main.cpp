// NUCLEO-F767ZI board layer: peripherals (pins.hpp), interrupt handlers, and the main loop that
// moves bytes and counter values between the hardware and the portable core (rfv::Core).
// The core is one static object (no heap). Time is the DWT cycle counter extended to 64 bits.
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "clock.hpp"
#include "pins.hpp"
#include "regs.hpp"
#include "rfv/config.hpp"
#include "rfv/core.hpp"

namespace {

using namespace reg;

// ----------------------------------------------------------------------------- RX ring buffers
// Single producer (the UART interrupt) / single consumer (the main loop); power-of-two sizes.
template <uint32_t N>
struct RxRing {
    static_assert((N & (N - 1)) == 0, "power of two");
    uint8_t buf[N];
    volatile uint32_t head = 0, tail = 0;
    uint32_t overflows = 0;
    void push_isr(uint8_t b) {
        const uint32_t h = head;
        if (h - tail == N) {
            ++overflows;
            return;
        }
        buf[h % N] = b;
        head = h + 1;
    }
    size_t pop(uint8_t* out, size_t max) {
        size_t n = 0;
        uint32_t t = tail;
        while (n < max && t != head) out[n++] = buf[t++ % N];
        tail = t;
        return n;
    }
};

RxRing<2048> g_ins_rx;    // 921600 baud = 92 bytes per ms: ~20 ms of VN-100 output
RxRing<256> g_radio_rx;

volatile bool g_tick_pending = false;
volatile uint32_t g_missed_ticks = 0;
alignas(4) uint8_t g_dma_buf[512];
volatile bool g_dma_busy = false;

rfv::Core g_core(rfv::default_config());

// --------------------------------------------------------------------------------- time base
uint64_t g_cyc_hi = 0;
uint32_t g_cyc_last = 0;
uint64_t cycles64() {  // called at least once per 19.8 s (every main-loop pass)
    const uint32_t c = DWT->CYCCNT;
    if (c < g_cyc_last) g_cyc_hi += 1ull << 32;
    g_cyc_last = c;
    return g_cyc_hi | c;
}
uint64_t cyc_to_us(uint64_t c) { return c / (board::kSysClkHz / 1000000u); }
uint64_t cyc_to_ns(uint64_t c) { return c * 125u / 27u; }  // 1e9 / 216e6 = 125 / 27

// ------------------------------------------------------------------------------------- GPIO
void pin_af(const board::Pin& p) {
    Gpio* g = gpio(p.port);
    g->MODER = (g->MODER & ~(3u << (2 * p.num))) | (2u << (2 * p.num));
    g->OSPEEDR |= 3u << (2 * p.num);
    g->AFR[p.num / 8] = (g->AFR[p.num / 8] & ~(0xFu << (4 * (p.num % 8)))) | (uint32_t(p.af) << (4 * (p.num % 8)));
}
void pin_pullup(const board::Pin& p) {
    Gpio* g = gpio(p.port);
    g->PUPDR = (g->PUPDR & ~(3u << (2 * p.num))) | (1u << (2 * p.num));
}
void pin_out(const board::Pin& p) {
    Gpio* g = gpio(p.port);
    g->MODER = (g->MODER & ~(3u << (2 * p.num))) | (1u << (2 * p.num));
}
void pin_write(const board::Pin& p, bool on) { gpio(p.port)->BSRR = on ? (1u << p.num) : (1u << (p.num + 16)); }

// ------------------------------------------------------------------------------- peripherals
void encoder_init(Tim* enc) {
    enc->CR1 = 0;
    enc->ARR = 0xFFFFFFFFu;
    enc->SMCR = 3u;                          // SMS = 011: encoder mode 3, x4
    enc->CCMR1 = 1u | (3u << 4) | (1u << 8) | (3u << 12);  // CC1S = CC2S = 01 (TI1, TI2), filter N = 8
    enc->CCER = 0;                           // CC1P = CC2P = 0: non-inverted
    enc->CNT = 0;
    enc->CR1 = 1u;                           // CEN
}

// Capture timer of one wheel: free running at 13.5 MHz; TI1 = CH1 xor CH2 (A xor B), CC1
// captures the counter at both edges of TI1, i.e. at every count change of the encoder.
void capture_init(Tim* cap) {
    cap->CR1 = 0;
    cap->PSC = board::kCapturePrescaler - 1u;
    cap->ARR = 0xFFFFu;
    cap->CR2 = 1u << 7;                      // TI1S: CH1, CH2, CH3 xor-ed onto TI1
    // CC1S = 01 (IC1 on TI1); the same input filter as the encoder timer (fCK_INT, N = 8), so the
    // capture and the encoder's count change land in the same timer clock (both timers run on
    // the 108 MHz APB1 timer clock and sample the same pins).
    cap->CCMR1 = 1u | (3u << 4);
    cap->CCER = 1u | (1u << 1) | (1u << 3);  // CC1E, CC1P = CC1NP = 1: both edges
    cap->EGR = 1u;                           // UG: load PSC
    cap->SR = 0;
    cap->CR1 = 1u;
}

// cts: hardware CTS flow control (RM0410, USART chapter, "RS232 hardware flow control": with
// USART_CR3.CTSE = 1 the transmitter checks nCTS before each frame and holds while it is high;
// a frame in progress completes). The TX DMA then simply waits, so the core's queue backs up.
void usart_init(Usart* u, uint32_t pclk, uint32_t baud, bool dma_tx, bool cts = false) {
    u->CR1 = 0;
    u->BRR = (pclk + baud / 2) / baud;       // oversampling by 16
    u->CR3 = (dma_tx ? (1u << 7) : 0u)       // DMAT
             | (cts ? (1u << 9) : 0u);       // CTSE (written while UE = 0, as CR3 requires)
    u->CR1 = (1u << 5) | (1u << 3) | (1u << 2) | 1u;  // RXNEIE, TE, RE, UE
}

void dma_start(size_t n) {
    DmaStream& s = DMA1->S[board::kRadioTxDmaStream];
    s.CR = 0;
    while (s.CR & 1u) {
    }
    DMA1->HIFCR = 0x3Du << 16;               // clear stream 6 flags
    s.PAR = reinterpret_cast<uint32_t>(&USART2->TDR);
    s.M0AR = reinterpret_cast<uint32_t>(g_dma_buf);
    s.NDTR = uint32_t(n);
    s.FCR = 0;
    g_dma_busy = true;
    s.CR = (board::kRadioTxDmaChannel << 25) | (1u << 10) | (1u << 6) | (1u << 4) | 1u;  // CHSEL, MINC, M2P, TCIE, EN
}

void timebase_init(uint32_t period_us) {
    TIM6->PSC = board::kApb1TimerHz / 1000000u - 1u;  // 1 MHz
    TIM6->ARR = period_us - 1u;
    TIM6->EGR = 1u;
    TIM6->SR = 0;
    TIM6->DIER = 1u;                         // UIE
    TIM6->CR1 = 1u;
}

void iwdg_init() {
    // RM0410 sequence: start (also starts the LSI), unlock, prescaler and reload, wait for the
    // update, refresh. LSI 17..47 kHz (32 typical): timeout 69..190 ms (~100 ms typical).
    IWDG->KR = 0xCCCCu;                      // start
    IWDG->KR = 0x5555u;                      // unlock PR/RLR
    IWDG->PR = 3u;                           // LSI / 32
    IWDG->RLR = 100u;                        // 100 LSI/32 periods
    while (IWDG->SR != 0u) {                 // PVU, RVU: the values reached the LSI domain
    }
    IWDG->KR = 0xAAAAu;                      // refresh with the new reload
}

void dwt_init() {
    *DEMCR |= 1u << 24;                      // TRCENA
    *DWT_LAR = 0xC5ACCE55u;
    DWT->CYCCNT = 0;
    DWT->CTRL |= 1u;                         // CYCCNTENA
}

// Capture pair of one wheel, updated when the capture flag says a new edge came: (CNT right after
// the captured edge, board time of the edge). CCR1 is read again after CNT: if it changed, an edge
// came in between and the pair is read again.
void read_edge(Tim* enc, Tim* cap, rfv_edge_capture& e, uint64_t now_ns) {
    if (!(cap->SR & 2u)) return;             // CC1IF: no new edge since the last read
    uint32_t t, c, cnt;
    do {
        t = cap->CCR1;                       // reading CCR1 clears CC1IF
        c = enc->CNT;
        cnt = cap->CNT;
    } while (t != cap->CCR1);
    const uint64_t age_ticks = (cnt - t) & 0xFFFFu;
    const uint64_t age_ns = age_ticks * 1000000000ull / board::kCaptureHz;
    e.count = c;
    e.time_ns = uint32_t(now_ns - age_ns);
}

}  // namespace

extern "C" void USART6_IRQHandler() {
    const uint32_t isr = USART6->ISR;
    if (isr & (1u << 5)) g_ins_rx.push_isr(uint8_t(USART6->RDR));
    if (isr & (1u << 3)) USART6->ICR = 1u << 3;  // ORECF
}

extern "C" void USART2_IRQHandler() {
    const uint32_t isr = USART2->ISR;
    if (isr & (1u << 5)) g_radio_rx.push_isr(uint8_t(USART2->RDR));
    if (isr & (1u << 3)) USART2->ICR = 1u << 3;
}

extern "C" void DMA1_Stream6_IRQHandler() {
    if (DMA1->HISR & (1u << 21)) {           // TCIF6
        DMA1->HIFCR = 1u << 21;
        g_dma_busy = false;
    }
}

extern "C" void TIM6_DAC_IRQHandler() {
    TIM6->SR = 0;
    (void)TIM6->SR;  // read back: the write must reach TIM6 before return, or the IRQ re-enters
    if (g_tick_pending) ++g_missed_ticks;
    g_tick_pending = true;
}

int main() {
    board::clock_init();
    RCC->AHB1ENR |= AHB1_GPIOA | AHB1_GPIOB | AHB1_GPIOC | AHB1_GPIOD | AHB1_GPIOH | AHB1_DMA1;
    RCC->APB1ENR |= APB1_TIM2 | APB1_TIM3 | APB1_TIM4 | APB1_TIM5 | APB1_TIM6 | APB1_USART2;
    RCC->APB2ENR |= APB2_USART6;
    (void)RCC->APB2ENR;

    for (const board::Pin& p : {board::kEnc1A, board::kEnc1B, board::kEnc2A, board::kEnc2B, board::kCap1A,
                                board::kCap1B, board::kCap2A, board::kCap2B}) {
        pin_af(p);
        pin_pullup(p);
    }
    for (const board::Pin& p : {board::kInsTx, board::kInsRx, board::kRadioTx, board::kRadioRx, board::kRadioCts})
        pin_af(p);
    pin_pullup(board::kInsRx);
    pin_pullup(board::kRadioRx);
    pin_pullup(board::kRadioCts);
    pin_out(board::kLedStatus);
    pin_out(board::kLedFault);

    const rfv::Config& cfg = g_core.config();
    dwt_init();
    encoder_init(TIM2);
    encoder_init(TIM5);
    capture_init(TIM3);
    capture_init(TIM4);
    usart_init(USART6, board::kApb2Hz, cfg.ins_baud, false);
    usart_init(USART2, board::kApb1Hz, cfg.radio_baud, true, true);  // XBee: CTS on PD3
    timebase_init(cfg.period_us);
    nvic_enable(board::kIrqUsart6);
    nvic_enable(board::kIrqUsart2);
    nvic_enable(board::kIrqDma1Stream6);
    nvic_enable(board::kIrqTim6Dac);
    iwdg_init();

    rfv_edge_capture edges[2] = {{0, 0}, {0, 0}};
    const uint32_t period_cycles = board::kSysClkHz / 1000000u * cfg.period_us;
    uint8_t buf[128];
    uint32_t led_ticks = 0;
    for (;;) {
        size_t n;
        while ((n = g_ins_rx.pop(buf, sizeof buf)) > 0) g_core.feed_ins(buf, n);
        while ((n = g_radio_rx.pop(buf, sizeof buf)) > 0) g_core.feed_radio(buf, n);
        const uint64_t now_cyc = cycles64();
        if (g_tick_pending) {
            g_tick_pending = false;
            const uint64_t now_ns = cyc_to_ns(now_cyc);
            const uint32_t c1 = TIM2->CNT, c2 = TIM5->CNT;
            read_edge(TIM2, TIM3, edges[0], now_ns);
            read_edge(TIM5, TIM4, edges[1], now_ns);
            g_core.tick(cyc_to_us(now_cyc), c1, c2, edges);
            const uint32_t busy = uint32_t(cycles64() - now_cyc);
            g_core.cpu_sample(busy, period_cycles);
            IWDG->KR = 0xAAAAu;              // refresh only while ticks run
            rfv_state st;
            g_core.get_state(&st);
            const bool fault = (st.flags & rfv::proto::TelemetryFlags::ins_fault) != 0;
            pin_write(board::kLedFault, fault);
            if (++led_ticks >= (fault ? 50u : 250u)) {
                led_ticks = 0;
                gpio(board::kLedStatus.port)->ODR ^= 1u << board::kLedStatus.num;
            }
        } else {
            g_core.poll(cyc_to_us(now_cyc));
        }
        if (!g_dma_busy) {
            n = g_core.take_radio_tx(g_dma_buf, sizeof g_dma_buf);
            if (n > 0) dma_start(n);
        }
        // VN-100 commands: a few short lines at boot, written by polling.
        while ((n = g_core.take_ins_tx(buf, sizeof buf)) > 0) {
            for (size_t i = 0; i < n; ++i) {
                while (!(USART6->ISR & (1u << 7))) {  // TXE
                }
                USART6->TDR = buf[i];
            }
        }
    }
}
